"""What a frame shows, as flat-shaded polygons: the terrain's solids and the robot's boxes, seen by an orbit camera.

Both the animation (:mod:`~robot.episode.render.animation`) and the page's
script (:mod:`~robot.episode.render.viewer`, the same steps in JavaScript)
draw with this: faces lit from one direction, the terrain's first, then the
robot's, each far to near (the robot stands on the terrain, so it is never
behind it but for a step's riser). The terrain is drawn in a corridor
``|y| <= CORRIDOR_HALF_WIDTH_M``, its tops as a checker of ``TILE_M``
squares fixed to the world, so that the ground moves past as the camera
follows the robot.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from robot.sim.terrain import GROUND_HALF_WIDTH_M

CORRIDOR_HALF_WIDTH_M = 1.0  #: the terrain is drawn for |y| up to this
TILE_M = 0.25  #: the side of the checker's squares
FLOOR_M = -0.04  #: the terrain's front faces reach down to here
VIEW_HALF_LENGTH_M = 2.5  #: terrain faces further along x from the camera's target are left out
TARGET_HEIGHT_M = 0.45  #: the camera looks at the pelvis's x, y = 0, this height
SKY = (0.93, 0.95, 0.98)  #: the background
LIGHT = np.array([0.35, -0.55, 0.76]) / np.linalg.norm([0.35, -0.55, 0.76])  #: towards the light
#: The faces of a box as corners of :meth:`robot.episode.render.poses.Poses.box_corners_m`: -x, +x, -y, +y, -z, +z.
BOX_FACES = np.array([[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]])

_GROUND = ((0.74, 0.76, 0.72), (0.66, 0.68, 0.64))  # the checker's two shades, on level ground
_RAISED = ((0.76, 0.70, 0.60), (0.68, 0.62, 0.52))  # on steps and ramps
_SIDE = (0.52, 0.52, 0.50)
_CUSHION = (0.84, 0.62, 0.40)
_BUMP = (0.52, 0.64, 0.80)
_BODY_COLOURS = (  # (name part, left, right): the first that the body's name contains
    (("sole", "hand"), (0.88, 0.50, 0.20), (0.88, 0.50, 0.20)),
    (("hip", "thigh", "shank", "ankle"), (0.62, 0.67, 0.76), (0.48, 0.53, 0.64)),
    (("shoulder", "arm", "wrist"), (0.67, 0.60, 0.74), (0.53, 0.46, 0.62)),
)
_TRUNK = (0.26, 0.34, 0.50)


@dataclass(frozen=True, eq=False)
class Faces:
    """Flat polygons: face i has the vertices ``vertices[starts[i]:starts[i + 1]]``.

    Parameters
    ----------
    vertices : numpy.ndarray
        (V, 3) world frame [m].
    starts : numpy.ndarray
        (n + 1,) int: where each face's vertices start, and their count at the end.
    colours : numpy.ndarray
        (n, 3) RGB in [0, 1], unlit.
    normals : numpy.ndarray
        (n, 3) unit normals, outwards: a face is seen from the side it points to.
    """

    vertices: np.ndarray
    starts: np.ndarray
    colours: np.ndarray
    normals: np.ndarray

    @classmethod
    def of(cls, polygons, colours, normals) -> Faces:
        """Faces from a list of polygons.

        Parameters
        ----------
        polygons : sequence of array-like
            Each (k, 3), k >= 3, its vertices in order round the face.
        colours, normals : sequence of array-like
            One (3,) each per polygon.

        Returns
        -------
        Faces
        """
        counts = [len(p) for p in polygons]
        return cls(np.concatenate([np.zeros((0, 3)), *(np.asarray(p, dtype=float) for p in polygons)]),
                   np.concatenate([[0], np.cumsum(counts)]).astype(int), np.asarray(colours, dtype=float).reshape(-1, 3),
                   np.asarray(normals, dtype=float).reshape(-1, 3))

    @property
    def centroids(self) -> np.ndarray:
        """(n, 3) each face's mean vertex."""
        return np.add.reduceat(self.vertices, self.starts[:-1]) / np.diff(self.starts)[:, None]


def body_colours(bodies) -> np.ndarray:
    """Each body's colour: trunk, legs, arms and the four limb ends apart, the left side lighter.

    Parameters
    ----------
    bodies : sequence of str
        Body names (:mod:`robot.sim.body`).

    Returns
    -------
    numpy.ndarray
        (B, 3) RGB in [0, 1].
    """
    def colour(name: str):
        for parts, left, right in _BODY_COLOURS:
            if any(part in name for part in parts):
                return left if name.startswith("left") else right
        return _TRUNK

    return np.array([colour(name) for name in bodies], dtype=float)


def box_faces(corners_m: np.ndarray, colours: np.ndarray) -> Faces:
    """The six faces of every box.

    Parameters
    ----------
    corners_m : numpy.ndarray
        (B, 8, 3), as :meth:`~robot.episode.render.poses.Poses.box_corners_m` gives them.
    colours : numpy.ndarray
        (B, 3) one per box.

    Returns
    -------
    Faces
        6 B quads, box by box.
    """
    quads = corners_m[:, BOX_FACES]  # (B, 6, 4, 3)
    normals = quads.mean(axis=2) - corners_m.mean(axis=1)[:, None, :]
    normals /= np.maximum(np.linalg.norm(normals, axis=-1, keepdims=True), 1e-12)
    count = len(corners_m) * 6
    return Faces(quads.reshape(-1, 3), np.arange(0, 4 * count + 1, 4), np.repeat(colours, 6, axis=0),
                 normals.reshape(-1, 3))


def terrain_faces(blocks: np.ndarray, cylinders: np.ndarray, ramps: np.ndarray, x_range_m) -> list[Faces]:
    """The terrain's solids in the corridor over ``x_range_m``, as faces: the ground, then what lies on it.

    Parameters
    ----------
    blocks, cylinders, ramps : numpy.ndarray
        As :class:`robot.sim.terrain.Terrain` holds them.
    x_range_m : (float, float)
        The stretch of ground to draw.

    Returns
    -------
    list of Faces
        Two layers to paint in order: the ground (the columns' and ramps' checkered tops, their front faces and
        the risers of steps), then the blocks (cushions) and bumps on it, so that the ground, whose faces are
        large, never covers them.
    """
    ground, on_top = _Polygons(), _Polygons()
    low, high = x_range_m
    is_column = blocks[:, 3] - blocks[:, 2] >= 2 * GROUND_HALF_WIDTH_M - 1e-9
    columns = blocks[is_column][np.argsort(blocks[is_column][:, 0])]
    under_ramps = [(max(x0, low), min(x1, high)) for x0, x1, *_ in ramps]
    for x_min, x_max, _, _, _, top, _ in columns:
        for start, end in _uncovered(max(x_min, low), min(x_max, high), under_ramps):
            ground.checker(start, end, top, _RAISED if top > 1e-9 else _GROUND)
    for before, after in itertools.pairwise(columns):
        x = after[0]
        if low <= x <= high and abs(after[5] - before[5]) > 1e-9 and not any(a <= x <= b for a, b in under_ramps):
            ground.riser(x, before[5], after[5])
    for (x_start, x_end, z_start, z_end, _), (x_min, x_max) in zip(ramps, under_ramps):
        gradient = (z_end - z_start) / (x_end - x_start)
        if x_min < x_max:
            ground.checker(x_min, x_max, z_start + (x_min - x_start) * gradient, _RAISED, slope=gradient)
    for x_min, x_max, y_min, y_max, z_min, z_max, _ in blocks[~is_column]:
        if x_max > low and x_min < high:
            on_top.box((max(x_min, low), max(y_min, -CORRIDOR_HALF_WIDTH_M), z_min),
                       (min(x_max, high), min(y_max, CORRIDOR_HALF_WIDTH_M), z_max), _CUSHION)
    for x, y, radius, z_min, z_max, _ in cylinders:
        if low <= x <= high:
            on_top.cylinder(x, y, radius, z_min, z_max)
    return [Faces.of(layer.polygons, layer.colours, layer.normals) for layer in (ground, on_top)]


def _uncovered(start: float, end: float, covers) -> list[tuple[float, float]]:
    """The parts of [start, end] outside every (low, high) of ``covers``."""
    pieces = [(start, end)] if start < end else []
    for low, high in covers:
        pieces = [part for a, b in pieces for part in ((a, min(b, low)), (max(a, high), b)) if part[1] - part[0] > 1e-9]
    return pieces


class _Polygons:
    """Faces being collected: polygons, their colours and normals."""

    def __init__(self):
        self.polygons, self.colours, self.normals = [], [], []

    def add(self, polygon, colour, normal) -> None:
        self.polygons.append(polygon)
        self.colours.append(colour)
        self.normals.append(np.asarray(normal, dtype=float) / np.linalg.norm(normal))

    def checker(self, x_min, x_max, z_m, shades, slope=0.0) -> None:
        """The top from height ``z_m`` at ``x_min``, rising by ``slope``, in squares; its front face down to the floor."""
        w = CORRIDOR_HALF_WIDTH_M
        xs, ys = _tile_edges(x_min, x_max), _tile_edges(-w, w)
        for x0, x1 in itertools.pairwise(xs):
            z0, z1 = z_m + (x0 - x_min) * slope, z_m + (x1 - x_min) * slope
            for y0, y1 in itertools.pairwise(ys):
                shade = shades[(math.floor((x0 + x1) / 2 / TILE_M) + math.floor((y0 + y1) / 2 / TILE_M)) % 2]
                self.add([(x0, y0, z0), (x1, y0, z1), (x1, y1, z1), (x0, y1, z0)], shade, (-slope, 0.0, 1.0))
            self.add([(x0, -w, FLOOR_M), (x1, -w, FLOOR_M), (x1, -w, z1), (x0, -w, z0)], _SIDE, (0.0, -1.0, 0.0))

    def riser(self, x, z_before, z_after) -> None:
        """The vertical face where the ground level changes from ``z_before`` to ``z_after`` at ``x``."""
        w = CORRIDOR_HALF_WIDTH_M
        low, high = sorted((z_before, z_after))
        self.add([(x, -w, low), (x, w, low), (x, w, high), (x, -w, high)], _SIDE,
                 (-1.0 if z_after > z_before else 1.0, 0.0, 0.0))

    def box(self, low, high, colour) -> None:
        """A box from corner ``low`` to ``high``, but its bottom."""
        corners = np.array([[(low, high)[i][0], (low, high)[j][1], (low, high)[k][2]]
                            for i in (0, 1) for j in (0, 1) for k in (0, 1)])
        for face, normal in zip(BOX_FACES, ((-1, 0, 0), (1, 0, 0), (0, -1, 0), (0, 1, 0), (0, 0, -1), (0, 0, 1))):
            if normal[2] >= 0:
                self.add(corners[face], colour, normal)

    def cylinder(self, x, y, radius, z_min, z_max, sides: int = 16) -> None:
        """An upright cylinder as a prism of ``sides`` sides."""
        angles = np.linspace(0, 2 * np.pi, sides, endpoint=False)
        ring = np.column_stack([x + radius * np.cos(angles), y + radius * np.sin(angles)])
        self.add(np.column_stack([ring, np.full(sides, z_max)]), _BUMP, (0, 0, 1))
        for i in range(sides):
            (x0, y0), (x1, y1) = ring[i], ring[(i + 1) % sides]
            middle = (angles[i] + angles[(i + 1) % sides] + (2 * np.pi if i == sides - 1 else 0)) / 2
            self.add([(x0, y0, z_min), (x1, y1, z_min), (x1, y1, z_max), (x0, y0, z_max)], _BUMP,
                     (np.cos(middle), np.sin(middle), 0))


def _tile_edges(low: float, high: float) -> np.ndarray:
    """``low``, the multiples of :data:`TILE_M` between, and ``high``."""
    inner = np.arange(math.floor(low / TILE_M) + 1, math.ceil(high / TILE_M)) * TILE_M
    return np.concatenate([[low], inner[(inner > low + 1e-9) & (inner < high - 1e-9)], [high]])


@dataclass(frozen=True)
class Camera:
    """A perspective camera that orbits a target point.

    Parameters
    ----------
    azimuth_deg : float
        The camera's direction from the target, about z from +x (-90: on the robot's right, looking at its side).
    elevation_deg : float
        Its height above the horizon, seen from the target.
    distance_m : float
        From the target.
    width_px, height_px : int
        The image.
    """

    azimuth_deg: float = -60.0
    elevation_deg: float = 20.0
    distance_m: float = 2.6
    width_px: int = 640
    height_px: int = 400

    @property
    def focal_px(self) -> float:
        """The focal length [px]: about 1.5 m of height in view at the target."""
        return 1.5 * self.height_px

    def axes(self, target_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The eye [m] and the view's right, up and forward unit vectors (rows).

        Parameters
        ----------
        target_m : numpy.ndarray
            (3,) the point looked at.

        Returns
        -------
        eye : numpy.ndarray
            (3,)
        basis : numpy.ndarray
            (3, 3)
        """
        az, el = math.radians(self.azimuth_deg), math.radians(self.elevation_deg)
        back = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
        forward = -back
        right = np.cross(forward, (0.0, 0.0, 1.0))
        right /= np.linalg.norm(right)
        return target_m + self.distance_m * back, np.array([right, np.cross(right, forward), forward])

    def project(self, points_m: np.ndarray, target_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Image coordinates (x right, y up, from the lower left corner) and depth of points.

        Parameters
        ----------
        points_m : numpy.ndarray
            (N, 3) world frame.
        target_m : numpy.ndarray
            (3,) the point looked at.

        Returns
        -------
        xy_px : numpy.ndarray
            (N, 2)
        depth_m : numpy.ndarray
            (N,) along the view; in front of the eye where positive.
        """
        eye, basis = self.axes(target_m)
        view = (points_m - eye) @ basis.T
        depth = view[:, 2]
        scale = self.focal_px / np.maximum(depth, 1e-6)
        return np.column_stack([self.width_px / 2 + view[:, 0] * scale,
                                self.height_px / 2 + view[:, 1] * scale]), depth


def draw_list(layers, camera: Camera, target_m: np.ndarray) -> tuple[list, np.ndarray]:
    """The polygons to paint, in order, and their lit colours: each layer's faces that face the eye, far to near.

    Parameters
    ----------
    layers : sequence of Faces
        Painted one after the other (the terrain's layers, then the robot).
    camera : Camera
    target_m : numpy.ndarray
        (3,) the point looked at.

    Returns
    -------
    polygons : list of numpy.ndarray
        Each (k, 2) image coordinates, y up.
    colours : numpy.ndarray
        (n, 3) RGB, lit.
    """
    eye, _ = camera.axes(target_m)
    polygons, colours = [], []
    for faces in (layer for layer in layers if len(layer.colours)):
        xy, depth = camera.project(faces.vertices, target_m)
        centroids = faces.centroids
        near_depth = np.minimum.reduceat(depth, faces.starts[:-1])
        shown = ((np.einsum("ij,ij->i", faces.normals, eye - centroids) > 0) & (near_depth > 0.05)
                 & (np.abs(centroids[:, 0] - target_m[0]) < VIEW_HALF_LENGTH_M))
        order = [i for i in np.argsort(-np.add.reduceat(depth, faces.starts[:-1]) / np.diff(faces.starts)) if shown[i]]
        light = 0.45 + 0.55 * np.clip(faces.normals @ LIGHT, 0.0, 1.0)
        polygons.extend(xy[faces.starts[i]:faces.starts[i + 1]] for i in order)
        colours.append(faces.colours[order] * light[order, None])
    return polygons, np.concatenate(colours) if colours else np.zeros((0, 3))
